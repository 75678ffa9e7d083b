# expect: no plugin library 'contcat'; did you mean 'contact'?
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.0011, 0, 0], radius: 0.0005}
plugins: [contcat]
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {time: 0.001}
