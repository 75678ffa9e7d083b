# Richefeu, Radjai & El Youssoufi (2006), the unconfined wet packing (pm ~ 0; paper Secs. 3-6,
# Figs. 2-9): 1000 spheres of 1, 1.5, 2 mm in equal numbers, Table 1 parameters, six frictionless
# walls without bridges, no gravity. Stages: compact (as compact.yaml) -> release (wet) -> hold.
# tools/reproduce --reduced runs compact.yaml first and resumes this scene from its checkpoint (the
# compaction there uses dt = 4e-6 s; run alone, this scene repeats it at 1e-6 s). Every open
# choice is commented at its stage and in compact.yaml; docs/reproduction.md has the results.
granframe: 1
name: richefeu2006-reduced-wet-unconfined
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
  # walls: false — the paper's walls carry no bridges.
  - {type: capillary/richefeu, kappa: 0.4, contact_angle: 0, lambda_c: 0.9, walls: false}
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
# Bridges are assigned by the release stage's action (liquid.distribute) on the compacted packing;
# the component list is compact.yaml's, so that this scene can resume from its checkpoint.
liquid: {type: liquid/homogeneous, water_content: 0.007, density: 1000, distribute_at: action}
boundaries:
  - {type: boundary/wall_box, pressure: 100, friction: 0}
stages:
  # Step 1, as compact.yaml (which runs it at dt = 4e-6 s): dry, frictionless, servo walls at 100 Pa.
  - name: compact
    set: {interactions.3.mu: 0}
    until: {equilibrium: {coulomb_cone: false}, max_time: 1.0, on_limit: continue}
  # Step 2: bridges into every gap within the debonding distance of the compacted packing
  # (the paper: "homogeneously distributed into all gaps within the debonding distance"),
  # friction on (mu = 0.4), the servo target drops to 1 Pa (0.6 % of p0 = kappa Rmax/<d>^2 =
  # 178 Pa): six walls cannot hold "zero pressure" and stay put (docs/protocol.md §5).
  # Fixed duration 0.1 s, so that the run time is known (the strict `equilibrium` condition
  # takes seconds of simulated time): the kinetic energy is ~1e-3 of the elastic energy by
  # then. How far from equilibrium each stage ends is measured and reported, and the chain
  # with every stage doubled is compared, in docs/reproduction.md.
  - name: release
    actions: [liquid.distribute]
    set: {boundaries.0.pressure: 1}
    until: {time: 0.1}
  # Step 3, the paper's pm ~ 0: the walls are held where the release left them and the wet
  # packing relaxes inside them for 0.1 s. It creeps (the viscous-regularised Coulomb law
  # has no tangential spring, so loaded contacts slide until their load relaxes): the wall
  # pressure rises by a few Pa, still ~0.03 p0. The paper's strict test (every contact inside
  # the Coulomb cone) is not reached in affordable time; docs/reproduction.md reports the
  # fraction of contacts outside the cone at the end of each stage.
  - name: hold
    set: {boundaries.0.mode: fixed}
    until: {time: 0.1}
observers:
  - {type: snapshot, at: stage_end}
  - {type: liquid, at: stage_end}
  - {type: bonds, at: stage_end}
  - {type: force_pdf, kappa: 0.4, at: stage_end}
  - {type: connectivity, at: stage_end}
  - {type: particle_stress, at: stage_end}
  - {type: pressure_pdf, kappa: 0.4, at: stage_end}
  - {type: partial_pressure, kappa: 0.4, at: stage_end}
  - {type: phases, at: stage_end}
  - {type: slice, kappa: 0.4, at: stage_end}
output: {series_every: 1000}
