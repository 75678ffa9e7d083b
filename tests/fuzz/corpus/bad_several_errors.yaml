# expect: 3 errors
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.0011, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: -1}
interactions:
  - {type: elastic/linear, kn: 1000, kk: 2}
  - {type: damping/normal_viscous}
run: {time: 0.001}
