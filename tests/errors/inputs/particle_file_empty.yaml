# expect: data/no_particles.txt: no particle lines found
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {file: data/no_particles.txt, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
