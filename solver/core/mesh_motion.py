"""The fluid mesh's motion: a barrier extension of the cell's displacement

Both geometries move the fluid's mesh by minimising the barrier energy
``w/2 (|F|^2 / J - 2 + EXTENSION_VOLUME (J - 1 - log J))`` of the
mesh's deformation gradient F (Winslow's distortion and the volume
change, both infinite at J = 0), with a weight w of
``EXTENSION_WEIGHT`` times the cell's shear modulus and a length scale,
small enough not to change the cell's shape.
"""

#: Relative weight of the mesh-extension operator (against the shear
#: modulus times the channel radius); small enough not to change D
EXTENSION_WEIGHT = 1e-4

#: Weight of the volume term of the barrier extension
EXTENSION_VOLUME = 1.0
