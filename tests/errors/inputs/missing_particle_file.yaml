# expect: data/does_not_exist.txt' cannot be opened
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {file: data/does_not_exist.txt, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
