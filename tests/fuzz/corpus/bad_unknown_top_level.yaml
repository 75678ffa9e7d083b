# expect: unknown key 'interaction'; did you mean 'interactions'?
# at: 8:1
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.0011, 0, 0], radius: 0.0005}
interaction:
  - {type: elastic/linear, kn: 1000}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {time: 0.001}
