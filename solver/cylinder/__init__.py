"""The cylindrical channel (axisymmetric, meridian plane): mesh, model, remeshing, shape and surface stresses"""
