// must not compile: pcl_bridge.h is private to planner (PCL types stay inside it).
#include "planner/pcl_bridge.h"
