# expect: interactions[1] (damping/normal_viscous): unknown key 'alpha_nn'; did you mean 'alpha_n'?
# at: 11:36
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.0011, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_nn: 0.8}
run: {time: 0.001}
