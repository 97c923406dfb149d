window:
  ? size: 5
map:
  resolution: 0.05
