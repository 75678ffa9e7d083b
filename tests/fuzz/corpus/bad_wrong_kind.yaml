# expect: 'elastic/linear' is a component of kind interaction, not integrator
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.0011, 0, 0], radius: 0.0005}
integrator: {type: elastic/linear, kn: 1}
run: {time: 0.001}
