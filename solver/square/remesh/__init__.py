"""Remeshing the square channel's fluid around the deformed cell"""
