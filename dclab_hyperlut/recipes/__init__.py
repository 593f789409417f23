"""Recipe files for dclab and DCscope (see :mod:`dclab_hyperlut.dclab_features`)"""
