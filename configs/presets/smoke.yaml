# Tiny and fast: for tests and a first look (all of it in a minute or two on 2 cores).
data:
  play:
    demos: 12            # 12 + 5 x 2 targets = 22 expert episodes: under a minute on 2 cores
    sets: 6
  targets:
    demos: 2
