# expect: expected a radius > 0 in m, found '-0.001'
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: -0.001}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {time: 0.001}
