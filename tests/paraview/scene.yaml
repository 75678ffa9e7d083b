# A small packing for the ParaView test: snapshots and particle pressures at three steps.
granframe: 1
name: paraview
seed: 3
materials: {glass: {density: 2700}}
domain: {box: [[0, 0, 0], [0.0048, 0.0048, 0.0048]], periodic: true}
particles:
  - {generate: lattice, diameter: 0.001, spacing: 0.00101, material: glass, random_velocity: 0.05,
     region: {box: [[0, 0, 0], [0.0048, 0.0048, 0.0048]]}}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.3}
observers:
  - {type: snapshot, every: 500}
  - {type: particle_stress, every: 500}
run: {steps: 1500}
