# Flat ground (robot/model.py: SceneSettings, ContactSettings explain each contact setting).
name: flat
