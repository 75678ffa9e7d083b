# expect: data/bad_line.txt:3: expected four numbers 'x y z radius' with radius > 0, found '0.003 0 0 abc'
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {file: data/bad_line.txt, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
