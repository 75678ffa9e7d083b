# expect: generate: random: count = 1000000000000 spheres
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {generate: random, count: 1000000000000, diameters: [0.001], material: glass, region: {box: [[0,0,0],[0.01,0.01,0.01]]}}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
