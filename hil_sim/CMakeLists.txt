# hil_sim: targets are added here by the module's owner.
