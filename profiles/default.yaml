# default: the default pipeline (about 33 minutes on a 2-core CPU, three seeds per variant). Applying any profile
# first resets every key that some profile sets to the defaults of the params models, so this empty overlay
# restores the defaults after `smoke` or `paper`. `diffslam profile show default` lists those keys and values.
{}
