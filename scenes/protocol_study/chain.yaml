# The preparation chain of tools/protocol_study (docs/protocol.md, "Protocol study"): 1000 spheres
# of Richefeu, Radjai & El Youssoufi (2006), Table 1, carried from the gas through four stages,
#   compact -> release -> hold -> confine,
# after which the bond coordination numbers are read at pm ~ 0 (end of hold) and at 100 Pa (end
# of confine). The tool runs this one file for every protocol: each protocol replaces whole stage
# entries with --set (e.g. --set 'stages.compact.set={interactions.3.mu: 0.1,
# boundaries.0.pressure: 3}', --set 'stages.compact.until={time: 0.2}'), so the stages below are
# the defaults only; `tools/protocol_study --list` prints every protocol's exact stages.
#
# Fixed by the paper (Table 1 and Sec. 2): d = 1, 1.5, 2 mm in equal numbers, glass 2700 kg/m^3,
# kn = 1000 N/m, alpha_n = 0.8, gamma_t = 1 N s/m, mu = 0.4, kappa = 0.4 N/m (theta = 0, c = 0.9),
# w = 0.007, water 1000 kg/m^3, dt = 1e-6 s, six rigid frictionless walls without bridges, no
# gravity. The base values below are Table 1's (mu = 0.4) and the paper's confining pressure
# (100 Pa, used by `confine`); a stage's `set:` lasts for that stage only.
# The gas, the servo walls and the wetting are those of scenes/richefeu2006/reduced/ (docs/protocol.md
# §1-5): random placement at solid fraction 0.23 in a 21.1 mm cube.
granframe: 1
name: protocol-study-chain
seed: 1
materials:
  glass: {density: 2700}
particles:
  - generate: random
    count: 1000
    diameters: [1.0e-3, 1.5e-3, 2.0e-3]
    number_fractions: [1, 1, 1]
    material: glass
    region: {box: [[0, 0, 0], [0.0211, 0.0211, 0.0211]]}
domain: {box: [[0, 0, 0], [0.0211, 0.0211, 0.0211]]}
integrator: {type: velocity_verlet, dt: 1.0e-6}   # Table 1
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
  # walls: false: the paper's walls carry no bridges.
  - {type: capillary/richefeu, kappa: 0.4, contact_angle: 0, lambda_c: 0.9, walls: false}
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
# Distributed by the stage that runs liquid.distribute (release by default: into every gap within
# the debonding distance of the packing as it stands).
liquid: {type: liquid/homogeneous, water_content: 0.007, density: 1000, distribute_at: action}
boundaries:
  - {type: boundary/wall_box, pressure: 100, friction: 0}
stages:
  # Dry compaction of the gas by the servo walls (protocols set its friction and pressure; these
  # are those of dry_low_then_wet at 3 Pa). At a few Pa the kinetic-energy test is not met (the
  # elastic energy is tiny and the packing creeps), so the 1.5 s limit ends it.
  - name: compact
    set: {interactions.friction/viscous_coulomb.mu: 0.4, boundaries.0.pressure: 3}
    until: {equilibrium: {coulomb_cone: false}, max_time: 1.5, on_limit: continue}
  # Wetting, then the servo target drops to 1 Pa (six walls cannot hold zero pressure and stay
  # put: docs/protocol.md §5).
  - name: release
    actions: [liquid.distribute]
    set: {boundaries.0.pressure: 1}
    until: {time: 0.1}
  # pm ~ 0: the walls held where the release left them; the packing relaxes inside them.
  - name: hold
    set: {boundaries.0.mode: fixed}
    until: {time: 0.1}
  # The paper's 100 Pa "applied to the wet packing prepared with pm = 0".
  - name: confine
    set: {boundaries.0.pressure: 100}
    until: {time: 0.15}
observers:
  - {type: snapshot, at: stage_end}
  - {type: liquid, at: stage_end}
  - {type: bonds, at: stage_end}
  - {type: particle_stress, at: stage_end}
output: {series_every: 1000}
