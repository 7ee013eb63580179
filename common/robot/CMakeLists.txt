# avf_robot: URDF -> KDL model, hierarchical controller, simulation plant (issue 4, in progress)
