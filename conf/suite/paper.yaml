# @package _global_
# Our eight scenarios on their 20 standard variations (seeds 0..19): the paper's three
# (nudge, recovery, slow-car) and five more.
scenarios: [nudge, recovery, slow-car, signalized-intersection, curvy-road, highway, merge, roundabout]
episodes: 20
seed_offset: 0
