"""Look-up table files of dclab-hyperlut (see README.md here)"""
