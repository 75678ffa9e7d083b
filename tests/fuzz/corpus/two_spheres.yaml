# Head-on collision of two 1 mm glass spheres with the paper's contact law (Table 1):
# linear spring kn = 1000 N/m with viscous normal damping alpha_n = 0.8. Expected restitution
# coefficient exp(-pi*alpha/sqrt(1-alpha^2)) = 0.0152 (no clip); see docs/laws.md.
granframe: 1
name: two-spheres
seed: 1
materials:
  glass: {density: 2700}
particles:
  - add: {position: [-0.00055, 0, 0], radius: 0.0005, velocity: [0.05, 0, 0], material: glass}
  - add: {position: [0.00055, 0, 0], radius: 0.0005, velocity: [-0.05, 0, 0], material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-7}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
run: {time: 0.002}
observers:
  - {type: snapshot, at: [start, end]}
output: {series_every: 10}
