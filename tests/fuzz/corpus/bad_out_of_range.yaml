# expect: kn: value -5 is out of range (0, inf)
# at: 10:32
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.0011, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: -5}
run: {time: 0.001}
