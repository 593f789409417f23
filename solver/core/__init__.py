"""The shared core: scene, solid laws, the steady FSI base, Newton, the continuation, observables"""
