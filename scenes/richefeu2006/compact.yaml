# Richefeu, Radjai & El Youssoufi (2006), step 1: the 8000-sphere gas compacted dry and
# frictionless to 100 Pa. The wet (wet_unconfined.yaml, wet_confined.yaml) and dry
# (dry_confined.yaml) packings of the paper all branch from this state (tools/reproduce resumes
# them from this run's checkpoint). docs/protocol.md and docs/reproduction.md give the reasons.
#
# Fixed by the paper (Table 1 and Sec. 2): N = 8000 (this file: 8000), d = 1, 1.5, 2 mm in equal
# numbers, glass 2700 kg/m^3, kn = 1000 N/m, alpha_n = 0.8, gamma_t = 1 N s/m, mu = 0.4,
# kappa = 0.4 N/m (theta = 0), w = 0.007, water 1000 kg/m^3, six rigid frictionless walls, no gravity.
# Open choices made here (the paper does not give them):
#  - gas: random placement at solid fraction 0.23 in a 42.2 mm cube (8000 x 2.16 mm^3 / 0.23),
#    below the stalling of random placement, far from jamming;
#  - compaction: dry, mu = 0 for this stage only (densest reproducible isotropic state, and no
#    spinning rattlers), servo walls at 100 Pa (the paper's confining pressure, so the wet and
#    the dry packings share it), wall mass = a layer one mean diameter thick (default),
#    damping ratio 0.05, max speed 0.1 m/s (docs/protocol.md §2-3);
#  - time step 4e-6 s in THIS run only, instead of Table 1's 1e-6 s: the stage is dry and
#    frictionless, so the only bounds are the contact ones that `granframe check` prints:
#    stability 2/w0 (sqrt(1+a^2) - a) = 2.56e-5 s, accuracy 20 steps per contact duration of
#    two 1 mm spheres = 4.18e-6 s. Every later stage runs at Table 1's 1e-6 s (the scenes that
#    resume from this run set their own dt). docs/reproduction.md measures what it changes;
#  - end of compaction: kinetic/elastic energy < 1e-4 and unbalanced force < 1e-3 of the mean
#    contact force (the `equilibrium` condition without the Coulomb test: mu = 0 here), or
#    1 s of compaction if that comes first (`on_limit: continue`: the chain goes on from the
#    state at 1 s, with a warning and /stages_at_limit/compact in results.h5). The 1000-sphere
#    packing meets the condition after ~0.33 s; the 8000-sphere one never does: frictionless and
#    marginally jammed, it keeps rearranging in small avalanches (measured over 2 s at 4e-6 s:
#    kinetic/elastic energy 0.006-0.03 from 0.8 s on, z = 4.78 at 1 s and at 2 s, box volume
#    0.095 % smaller at 2 s than at 1 s; with the walls then held fixed it still did not settle
#    within 0.18 s). docs/reproduction.md reports the state each compaction ended in.
# The component list (laws, liquid, walls, observers, one condition) is the same in the four
# scenes: a checkpoint can only be resumed by a scene with the same components.
granframe: 1
name: richefeu2006-compact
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
integrator: {type: velocity_verlet, dt: 4.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
  # walls: false — the paper's walls carry no bridges.
  - {type: capillary/richefeu, kappa: 0.4, contact_angle: 0, lambda_c: 0.9, walls: false}
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
# Listed for the scenes that resume from this one; never distributed here: this packing is dry.
liquid: {type: liquid/homogeneous, water_content: 0.007, density: 1000, distribute_at: action}
boundaries:
  - {type: boundary/wall_box, pressure: 100, friction: 0}
stages:
  - name: compact
    set: {interactions.3.mu: 0}
    until: {equilibrium: {coulomb_cone: false}, max_time: 1.0, on_limit: continue}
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
