"""Grasp synthesis in Warp: BODex bilevel QP energy, DFC/TDG baselines, coarse-to-fine optimiser.

```python
from factory.grasp.synthesize import synthesize
results = synthesize(pack, objects, SynthesisOptions(n_seeds=64), rngs, "cuda:0")
```

Only the light types are re-exported here, so that `factory.stages.grasps` can build its
params without importing Warp; the phases are the modules `wrench`, `qp`, `bodex`, `dfc`,
`tdg`, `energy`, `contact`, `penetration`, `seed`, `optimize`, `squeeze`, `synthesize`,
`io` (the `grasps.npz` artifact).
"""

from factory.grasp.types import Energy as Energy
from factory.grasp.types import GraspObject as GraspObject
from factory.grasp.types import GraspResult as GraspResult
from factory.grasp.types import Squeeze as Squeeze
from factory.grasp.types import SynthesisOptions as SynthesisOptions
