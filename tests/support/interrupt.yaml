# The interrupt tests' scene (tests/unit/test_interrupt.cpp), also what tools/kill_loop.sh kills:
# 64 spheres colliding in a periodic box, ~1 s on one thread (~10 s under ASan): long enough that
# a signal sent after the first checkpoint and snapshot flush lands mid-run on a fast machine.
# Snapshots every 2000 steps and one at the end (the state compared across runs).
granframe: 1
name: interrupt
seed: 11
materials: {glass: {density: 2700}}
domain: {box: [[0, 0, 0], [0.0048, 0.0048, 0.0048]], periodic: true}
particles:
  - {generate: lattice, diameter: 0.001, spacing: 0.0012, material: glass, random_velocity: 0.05,
     region: {box: [[0, 0, 0], [0.0048, 0.0048, 0.0048]]}}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.3}
observers:
  - {type: snapshot, every: 2000, at: end}
output: {series_every: 50, flush_every: 5000, checkpoint_every_s: 0.1}
stages:
  - {name: first, until: {steps: 40000}}
  - {name: second, set: {integrator.dt: 5.0e-7}, until: {steps: 60000}}
