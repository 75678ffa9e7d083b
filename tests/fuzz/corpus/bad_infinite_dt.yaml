# expect: dt: expected a finite number, found '.inf'
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.0011, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: .inf}
run: {time: 0.001}
