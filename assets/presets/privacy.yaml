# The privacy audit's scene: the lab with private text on every kind of sensitive object:
# two posters at the camera's height, and an A4 statement, an ID card, a passport page and a
# monitor showing a chat window on its tables.
layout: lab
num_rooms: 1
clutter: 1
sensitive: [poster, poster, document, id_card, passport, monitor]
# The audit's attackers (assets/models/attacker_*.pt, `make attacker`) were trained on classic
# privacy scenes, so the audit keeps them in that dress until both are made again on home.
style: classic
