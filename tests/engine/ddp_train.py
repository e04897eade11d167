"""Run by the DDP tests under `torchrun --nproc_per_node 2`: a tiny grasp training on the sample set.

    ddp_train.py OUT [SETTINGS_JSON]
"""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hitlgrasp.data.grasp_dataset import GraspDataset  # noqa: E402
from hitlgrasp.engine.trainer import Trainer  # noqa: E402
from hitlgrasp.models.grasp_detector.training import GraspTask  # noqa: E402
from tiny import SAMPLE_SIM, tiny_run  # noqa: E402

if __name__ == "__main__":
    config = tiny_run(train=json.loads(sys.argv[2]) if len(sys.argv) > 2 else {})
    data = GraspDataset(SAMPLE_SIM, None, config.model.width, config.model.height)
    Trainer(GraspTask(config, data), data, Path(sys.argv[1]), progress=False).fit()
