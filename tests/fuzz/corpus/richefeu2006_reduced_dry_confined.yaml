# Richefeu, Radjai & El Youssoufi (2006), the dry packing at 100 Pa (paper Sec. 7, Figs. 10, 13):
# the compacted state of compact.yaml with friction on under 100 Pa, no liquid. tools/reproduce --reduced
# resumes it from compact.yaml's checkpoint; run alone, it repeats the compaction at 1e-6 s.
granframe: 1
name: richefeu2006-reduced-dry-confined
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
# Never distributed in this scene: the capillary law and the liquid are listed so that the scene
# can resume from compact.yaml's checkpoint (same components); with no water no bridge forms.
liquid: {type: liquid/homogeneous, water_content: 0.007, density: 1000, distribute_at: action}
boundaries:
  - {type: boundary/wall_box, pressure: 100, friction: 0}
stages:
  # Step 1, as compact.yaml (which runs it at dt = 4e-6 s): dry, frictionless, servo walls at 100 Pa.
  - name: compact
    set: {interactions.3.mu: 0}
    until: {equilibrium: {coulomb_cone: false}, max_time: 1.0, on_limit: continue}
  # The paper's dry packing: "the same packing compressed isotropically for pm = 100 Pa without
  # capillary cohesion". The compacted dry state (step 1) gets friction on (mu = 0.4) under the
  # same 100 Pa servo, for 0.03 s. No liquid is ever distributed: the capillary law and the
  # liquid stay in the component list only so that this scene can resume from compact.yaml's
  # checkpoint (a dry contact has no film, so no bridge ever forms).
  - name: confine_dry
    until: {time: 0.03}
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
