# expect: has no snapshot at step 99
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {file: data/mismatched_arrays.h5, snapshot: '99', material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
