# expect: generate: lattice: the region holds
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {generate: lattice, diameter: 0.000001, material: glass, region: {box: [[0,0,0],[1000,1000,1000]]}}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
