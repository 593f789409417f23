"""From runs to tables: cleaning, densifying, the hull's complement, building"""
