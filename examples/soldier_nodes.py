"""The node class of examples/soldier.json, as in the README.

  b3py validate examples/soldier.json --nodes examples/soldier_nodes.py:NODES
  b3py tick examples/soldier.json --nodes examples/soldier_nodes.py:NODES --target examples/near.json
"""

import b3py


class IsEnemyVisible(b3py.Condition):
    props = (b3py.Prop("range", b3py.Number(), 10, "metres"),)   # typed, with a default

    def tick(self, tick):
        return b3py.SUCCESS if tick.target["distance"] <= self.range else b3py.FAILURE


NODES = [IsEnemyVisible]
