"""The classic runtime: statuses, typed properties, the blackboard, the node base class and its
fixed driver, the tick, the tree, the compiled tick path, and the built-in composites,
decorators and actions. Imports only ``b3py.base``.
"""
