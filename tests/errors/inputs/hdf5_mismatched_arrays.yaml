# expect: data/mismatched_arrays.h5' snapshot 0000000000: position holds 2 spheres, radius 5, velocity 2
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {file: data/mismatched_arrays.h5, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
