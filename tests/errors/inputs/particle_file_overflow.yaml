# expect: data/overflow_radius.txt:1: expected four numbers
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {file: data/overflow_radius.txt, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
