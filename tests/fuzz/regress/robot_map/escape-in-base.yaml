robot: toy
urdf: toy
root: pelvis
base: "\e[2J"
