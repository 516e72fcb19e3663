// dlsm_joints: joint geometry (planes, discs, polygons, joint sets), mesh readers (STL, OBJ) and the cutting
// of continuum bonds by joint triangles (paper section 2.2).
#pragma once

#include "dlsm/joints/cutting.hpp"
#include "dlsm/joints/geometry.hpp"
#include "dlsm/joints/mesh.hpp"
