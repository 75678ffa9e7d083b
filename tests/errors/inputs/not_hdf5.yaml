# expect: data/not_hdf5.h5' is not a readable HDF5 file
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - {file: data/not_hdf5.h5, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 1}
