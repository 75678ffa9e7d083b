# Dry counterpart of scenes/prepare_wet_1000.yaml at 100 Pa: the same 1000 spheres, the same
# random gas (same seed and region) and the same frictionless compaction at 100 Pa, then
# friction on (mu = 0.4) and relaxation to equilibrium under the 100 Pa confinement. No liquid.
# Table 1 parameters, no gravity, frictionless walls. Reasons: docs/protocol.md.
granframe: 1
name: prepare-dry-1000
seed: 1
materials:
  glass: {density: 2700}
particles:
  - generate: random
    count: 1000
    diameters: [1.0e-3, 1.5e-3, 2.0e-3]
    number_fractions: [1, 1, 1]
    material: glass
    region: {box: [[0, 0, 0], [0.021, 0.021, 0.021]]}
domain: {box: [[0, 0, 0], [0.021, 0.021, 0.021]]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
boundaries:
  - {type: boundary/wall_box, pressure: 100, friction: 0}
stages:
  - name: compact
    set: {interactions.2.mu: 0}
    until: {equilibrium: {coulomb_cone: false}, max_time: 1.0}
  # Friction on at the same pressure. The Coulomb test leaves out contacts with less than 10 %
  # of the mean elastic force, as in the wet scene: at rest (kinetic/elastic energy ~1e-7),
  # 0.4 % of the contacts, all nearly unloaded, still slide for ever (docs/protocol.md).
  - name: confine
    until: {equilibrium: {cone_min_force: 0.1}, max_time: 1.0}
observers:
  - {type: snapshot, at: stage_end}
  - {type: particle_stress, at: stage_end}
  - {type: bonds, at: stage_end}
  - {type: force_pdf, kappa: 0.4, at: stage_end}
output: {series_every: 500}
