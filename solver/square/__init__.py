"""The square channel (3D, eighth domain): mesh, developed duct flow, model, remeshing, shape and surface stresses"""
