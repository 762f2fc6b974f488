# Tiny and fast: for tests and a first look (all of it in a minute or two on 2 cores).
data:
  play:
    demos: 24
    sets: 6
  targets:
    demos: 2
