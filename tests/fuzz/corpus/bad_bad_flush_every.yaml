# expect: output.flush_every: expected a whole number of steps >= 0 (0: by wall time only), found '-5'
# at: 8:23
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: 1.0e-6}
output: {flush_every: -5}
run: {steps: 1}
