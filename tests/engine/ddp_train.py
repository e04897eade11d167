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
from tiny import SAMPLE_SIM, tiny_config, tiny_settings  # noqa: E402

if __name__ == "__main__":
    cfg = tiny_config(validation_images=2)
    data = GraspDataset(SAMPLE_SIM, None, cfg.width, cfg.height)
    settings = tiny_settings(**(json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}))
    Trainer(GraspTask(cfg, data), data, Path(sys.argv[1]), settings, progress=False).fit()
