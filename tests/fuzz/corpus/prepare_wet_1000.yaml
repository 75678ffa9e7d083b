# Wet packing of the paper at 1/8 size: 1000 glass spheres, d = 1, 1.5, 2 mm in equal numbers,
# Table 1 parameters (kn = 1000 N/m, alpha_n = 0.8, gamma_t = 1 N s/m, mu = 0.4, kappa = 0.4 N/m,
# w = 0.007, dt = 1e-6 s), no gravity, six frictionless walls without bridges.
# Protocol (docs/protocol.md gives the reasons): random gas -> frictionless isotropic compaction
# at 100 Pa -> wetting (liquid.distribute) with friction on and release to pm = 1 Pa -> walls
# held fixed, relaxation to equilibrium (the paper's pm ~ 0 state) -> confinement at 100 Pa.
# A snapshot, the liquid balance and the paper's statistics are written at the end of each stage.
# The dry counterpart is scenes/prepare_dry_1000.yaml.
granframe: 1
name: prepare-wet-1000
seed: 1
materials:
  glass: {density: 2700}
particles:
  - generate: random
    count: 1000
    diameters: [1.0e-3, 1.5e-3, 2.0e-3]
    number_fractions: [1, 1, 1]
    material: glass
    region: {box: [[0, 0, 0], [0.021, 0.021, 0.021]]}   # solid fraction 0.23: a gas
domain: {box: [[0, 0, 0], [0.021, 0.021, 0.021]]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
  - {type: capillary/richefeu, kappa: 0.4, contact_angle: 0, lambda_c: 0.9, walls: false}
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
liquid: {type: liquid/homogeneous, water_content: 0.007, density: 1000, distribute_at: action}
boundaries:
  - {type: boundary/wall_box, pressure: 100, friction: 0}
stages:
  # Dry and frictionless: the densest reproducible isotropic state, and no spin is created
  # (friction during compaction leaves spinning rattlers that never let the Coulomb test pass).
  - name: compact
    set: {interactions.3.mu: 0}
    until: {equilibrium: {coulomb_cone: false}, max_time: 1.0}
  # Bridges go into every gap within the debonding distance of the compacted packing; the
  # walls then back off to a small target (1 Pa, 0.6 % of p0 = kappa Rmax / <d>^2) so that the
  # packing holds itself together. Ends once quasi-static; the strict test is the next stage's.
  - name: release
    actions: [liquid.distribute]
    set: {boundaries.0.pressure: 1}
    until: {equilibrium: {coulomb_cone: false, kinetic_energy_ratio: 1.0e-3, unbalanced_force: 1.0e-2}, max_time: 1.0}
  # pm ~ 0: the walls stop where the release left them, the packing relaxes inside them. The
  # Coulomb test leaves out contacts with less than 10 % of the mean elastic force: contacts
  # opening under a tensile bond slide at a threshold that tends to 0 (docs/protocol.md).
  - name: hold
    set: {boundaries.0.mode: fixed}
    until: {equilibrium: {cone_min_force: 0.1, outside_cone_fraction: 0.05}, max_time: 1.5}
  # Confinement: the servo brings the walls back to 100 Pa.
  - name: confine
    until: {equilibrium: {cone_min_force: 0.1, outside_cone_fraction: 0.05}, max_time: 1.5}
observers:
  - {type: snapshot, at: stage_end}
  - {type: liquid, at: stage_end}
  - {type: particle_stress, at: stage_end}
  - {type: bonds, at: stage_end}
  - {type: force_pdf, kappa: 0.4, at: stage_end}
output: {series_every: 500}
