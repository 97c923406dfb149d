window:
  size: 5
map:
  resolution: 0.1
loop:
  enabled: false
