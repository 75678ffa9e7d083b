# The dry counterpart of wet_packing.yaml (same particles, same laws without liquid), compacted
# at 1 kPa then held at 100 Pa: the paper's dry reference for Figs. 10 and 13. The observers
# normalise by the same f0 = kappa Rmax as the wet packing so that both overlay.
granframe: 1
name: analysis-dry-packing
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
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
boundaries:
  - {type: boundary/wall_box, pressure: 1000, friction: 0}
stages:
  - name: compact
    until: {time: 0.1}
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
