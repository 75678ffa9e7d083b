# expect: particles: snapshot: expected 'last' or a step number, found 'latest'
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {file: data/mismatched_arrays.h5, snapshot: latest, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
