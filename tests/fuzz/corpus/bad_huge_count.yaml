# expect: count: expected a whole number
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {generate: random, count: 1e40, diameters: [0.001], material: glass, region: {box: [[0,0,0],[0.01,0.01,0.01]]}}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {time: 0.001}
