# expect: a scene is a YAML map
- granframe
- 1
