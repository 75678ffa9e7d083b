# Two 1 mm glass spheres joined by one capillary bridge (paper's laws, Table 1) meet head-on at
# 0.1 m/s relative speed: below the sticking speed (0.145 m/s for this 1 nL bridge without damping,
# higher with alpha_n = 0.8, which dissipates most of the impact) they stay bonded and settle at
# the overlap kappa R / kn = 0.2 um (R = sqrt(Ri Rj) = 0.5 mm). See docs/laws.md.
granframe: 1
name: wet-pair
seed: 1
materials:
  glass: {density: 2700}
particles:
  - add: {position: [-0.00052, 0, 0], radius: 0.0005, velocity: [0.05, 0, 0], material: glass}
  - add: {position: [0.00052, 0, 0], radius: 0.0005, velocity: [-0.05, 0, 0], material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-7}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
  - {type: capillary/richefeu, kappa: 0.4, contact_angle: 0, lambda_c: 0.9}
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
liquid: {type: liquid/homogeneous, bridge_volume: 1.0e-12}
run: {time: 0.005}
observers:
  - {type: snapshot, at: [start, end]}
  - {type: liquid, at: end}
output: {series_every: 100}
