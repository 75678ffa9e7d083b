# Isotropic compaction of a dry granular gas: 500 glass spheres (d = 1, 1.5, 2 mm in equal
# numbers, Table 1 contact law, no gravity, frictionless walls) placed at random at solid
# fraction 0.23, compacted by the wall_box servo to 100 Pa without friction, then relaxed to
# equilibrium with friction (mu = 0.4) at the same pressure. The building block of the
# preparation protocol (docs/protocol.md); about half a minute on one core.
granframe: 1
name: compaction-dry
seed: 1
materials:
  glass: {density: 2700}
particles:
  - generate: random
    count: 500
    diameters: [1.0e-3, 1.5e-3, 2.0e-3]
    number_fractions: [1, 1, 1]
    material: glass
    region: {box: [[0, 0, 0], [0.0167, 0.0167, 0.0167]]}
domain: {box: [[0, 0, 0], [0.0167, 0.0167, 0.0167]]}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
boundaries:
  # Servo law and defaults (wall mass, damping_ratio 0.05, max_speed 0.1 m/s): docs/protocol.md.
  - {type: boundary/wall_box, pressure: 100, friction: 0}
stages:
  # mu = 0 for the compaction only (set: lasts for the stage); the Coulomb test is off because
  # friction/viscous_coulomb marks every sliding contact outside the cone when mu = 0.
  - name: compact
    set: {interactions.2.mu: 0}
    until: {equilibrium: {coulomb_cone: false}, max_time: 1.0}
  # Friction on: a frictionless equilibrium is a frictional one too (no tangential load), so
  # this ends within a few checks; contacts with < 10 % of the mean elastic force are left out
  # of the Coulomb test (nearly unloaded contacts of spinning rattlers slide for ever).
  - name: relax
    until: {equilibrium: {cone_min_force: 0.1}, max_time: 0.5}
observers:
  - {type: snapshot, at: stage_end}
output: {series_every: 500}
