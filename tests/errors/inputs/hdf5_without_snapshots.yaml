# expect: data/no_snapshots.h5' has no /snapshots group
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {file: data/no_snapshots.h5, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
