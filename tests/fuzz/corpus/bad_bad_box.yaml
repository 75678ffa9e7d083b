# expect: box upper corner must exceed the lower one on every axis (axis y)
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {generate: lattice, diameter: 0.001, material: glass, region: {box: [[0,0.01,0],[0.01,0,0.01]]}}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {time: 0.001}
