# Richefeu, Radjai & El Youssoufi (2006), the wet packing confined at 100 Pa (paper Sec. 7, Figs.
# 10, 11, 13-15): "an isotropic stress pm = 100 Pa applied to the wet packing prepared with pm = 0".
# tools/reproduce resumes it from wet_unconfined.yaml's checkpoint (end of hold).
#
# Fixed by the paper (Table 1 and Sec. 2): N = 8000 (this file: 8000), d = 1, 1.5, 2 mm in equal
# numbers, glass 2700 kg/m^3, kn = 1000 N/m, alpha_n = 0.8, gamma_t = 1 N s/m, mu = 0.4,
# kappa = 0.4 N/m (theta = 0), w = 0.007, water 1000 kg/m^3, dt = 1e-6 s, six rigid frictionless
# walls, no gravity. Open choices (docs/protocol.md, "The protocol study"):
#  - gas: random placement at solid fraction 0.23 in a 42.2 mm cube;
#  - the assembly is wet from the start (liquid as films, bridges formed on contact), at the
#    paper's friction, under servo walls at p_c = 60 Pa: p_c is the one calibrated knob, chosen so
#    that z ~ 6 at pm ~ 0 (the one number the paper gives about its preparation) on the 8000-sphere
#    set: z = 5.88 at 45 Pa, 6.10 at 60 Pa (seed 1; 1000 spheres: 5.94 at 60 Pa; docs/protocol.md);
#  - then the paper's "liquid bonds homogeneously distributed into all gaps within the debonding
#    distance": the water is redistributed in equal bridges over every such gap (the fixed point of
#    docs/laws.md) as the walls release to 1 Pa;
#  - pm ~ 0 is held by fixing the walls where the release left them;
#  - stage lengths: the assembly lasts 0.3 s (the servo holds p_c from 0.1 s on; the packing then
#    creeps, so the length belongs to the calibrated preparation); the wet stages have fixed
#    lengths: under the paper's friction law the packings creep and never pass the paper's
#    Coulomb test (docs/protocol.md measures the creep and shows the statistics do not depend on
#    the lengths), and docs/reproduction.md measures how far from equilibrium each stage ends.
# The component list is the same in the four scenes: a checkpoint is resumed by a scene with the
# same components (stages may be appended after the checkpoint's).
granframe: 1
name: richefeu2006-wet-confined
seed: 1
materials:
  glass: {density: 2700}
particles:
  - generate: random
    count: 8000
    diameters: [1.0e-3, 1.5e-3, 2.0e-3]
    number_fractions: [1, 1, 1]
    material: glass
    region: {box: [[0, 0, 0], [0.0422, 0.0422, 0.0422]]}
domain: {box: [[0, 0, 0], [0.0422, 0.0422, 0.0422]]}
integrator: {type: velocity_verlet, dt: 1.0e-6}   # Table 1
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
  # walls: false: the paper's walls carry no bridges.
  - {type: capillary/richefeu, kappa: 0.4, contact_angle: 0, lambda_c: 0.9, walls: false}
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
# Placed as films by the assembly's action; the release stage redistributes it into the gaps.
liquid: {type: liquid/homogeneous, water_content: 0.007, density: 1000, distribute_at: action, initial_placement: films}
boundaries:
  - {type: boundary/wall_box, pressure: 100, friction: 0}
stages:
  # Step 1: the wet assembly from the gas (films, bridges on contact), mu = 0.4, servo at 60 Pa.
  - name: compact
    set: {boundaries.0.pressure: 60}
    actions: [liquid.distribute]
    until: {time: 0.3}
  # Step 2: the water into every gap within the debonding distance (equal bridges, the fixed
  # point), walls to 1 Pa (0.6 % of p0 = 178 Pa: six walls cannot hold zero pressure and stay put).
  - name: release
    set: {boundaries.0.pressure: 1, liquid.initial_placement: gaps}
    actions: [liquid.distribute]
    until: {time: 0.1}
  # Step 3, the paper's pm ~ 0: walls held where the release left them.
  - name: hold
    set: {boundaries.0.mode: fixed}
    until: {time: 0.1}
  # Step 4: 100 Pa applied to the pm ~ 0 wet packing (servo at the base pressure).
  - name: confine
    until: {time: 0.15}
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
