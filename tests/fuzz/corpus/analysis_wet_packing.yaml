# A small version of the paper's wet packing, to make the analysis figures (docs/analysis.md):
# 1 / 1.5 / 2 mm glass spheres in equal numbers, Table 1 laws, six frictionless walls, no gravity.
# Stages: compact dry with the walls at 1 kPa; wet (w = 0.007, bridges in every gap within the
# debonding distance) and release the walls to p = 0; confine the wet packing at 100 Pa.
# The observers fire at the end of each stage (latest = confined; the <step>/ history holds
# the compacted and the unconfined states). For illustration, not the paper's reproduction:
# 1000 particles instead of 8000, and stages of fixed duration (the packing is nearly, not
# strictly, at rest: the `equilibrium` criterion takes far longer). About 400 000 steps.
granframe: 1
name: analysis-wet-packing
seed: 1
materials:
  glass: {density: 2700}
particles:
  - generate: random
    count: 1000
    diameters: [1.0e-3, 1.5e-3, 2.0e-3]
    material: glass
    region: {box: [[0, 0, 0], [0.0195, 0.0195, 0.0195]]}
domain: {box: [[0, 0, 0], [0.0195, 0.0195, 0.0195]]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
  - {type: capillary/richefeu, kappa: 0.4, contact_angle: 0, lambda_c: 0.9}
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
liquid: {type: liquid/homogeneous, water_content: 0.007, density: 1000, distribute_at: action}
boundaries:
  - {type: boundary/wall_box, pressure: 1000, friction: 0}
stages:
  - name: compact
    until: {time: 0.1}
  - name: wet
    actions: [liquid.distribute]
    set: {boundaries.0.pressure: 0}
    until: {time: 0.15}
  - name: confine
    set: {boundaries.0.pressure: 100}
    until: {time: 0.15}
# measurement_box: particles — at p = 0 the servo walls move off the packing, so nu is measured
# in the particles' bounding box rather than between the walls.
observers:
  - {type: bonds, at: stage_end}
  - {type: force_pdf, kappa: 0.4, at: stage_end}
  - {type: connectivity, at: stage_end}
  - {type: particle_stress, measurement_box: particles, at: stage_end}
  - {type: pressure_pdf, kappa: 0.4, measurement_box: particles, at: stage_end}
  - {type: partial_pressure, kappa: 0.4, measurement_box: particles, at: stage_end}
  - {type: phases, measurement_box: particles, at: stage_end}
  - {type: slice, kappa: 0.4, measurement_box: particles, at: stage_end}
  - {type: snapshot, at: stage_end}
output: {series_every: 1000}
