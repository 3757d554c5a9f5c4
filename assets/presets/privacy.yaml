# The privacy audit's scene: the lab with four posters of private text (a name, an ID and an
# account number each) hung at the camera's height.
layout: lab
num_rooms: 1
clutter: 1
sensitive_posters: 4
