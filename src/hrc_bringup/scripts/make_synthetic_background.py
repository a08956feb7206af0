"""Background model of the synthetic cell (default_scene() without the person) for the demo graph.

Run from the repository root: .venv/bin/python src/hrc_bringup/scripts/make_synthetic_background.py
Writes src/hrc_bringup/hrc_bringup/config/background_synthetic.npz (12 empty frames, 3 noise seeds).
"""

from pathlib import Path

from hrc_perception.cloud import Cloud
from hrc_perception.config import load_config
from hrc_perception.pipeline import learn_background
from hrc_sim.camera import Scene, SyntheticD415, default_objects

cfgdir = Path("src/hrc_bringup/hrc_bringup/config")
cfg = load_config(cfgdir / "perception_synthetic.yaml")
empty = Scene(objects=default_objects(), person=None)
clouds = []
for seed in range(3):
    cam = SyntheticD415(seed=seed)
    for k in range(4):
        fr = cam.render(empty, t=0.1 * k)
        clouds.append(Cloud(fr.xyz, fr.rgb, stamp=fr.stamp))
bg = learn_background(clouds, cfg)
bg.save(cfgdir / "background_synthetic.npz")
print(bg.ids.size, bg.frames)
