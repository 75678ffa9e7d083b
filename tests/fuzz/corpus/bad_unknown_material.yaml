# expect: unknown material 'glas'; did you mean 'glass'?
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005, material: glas}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {time: 0.001}
