#pragma once
/// Internal: conversion between graspsim::PointCloud and PCL types. Include
/// only from .cc files (PCL headers are heavy).
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "planner/cloud.h"

namespace graspsim {

pcl::PointCloud<pcl::PointXYZ>::Ptr ToPclXyz(const base::PointCloud& cloud);
pcl::PointCloud<pcl::PointNormal>::Ptr ToPclPointNormal(const base::PointCloud& cloud);
pcl::PointCloud<pcl::Normal>::Ptr ToPclNormals(const base::PointCloud& cloud);
base::PointCloud FromPcl(const pcl::PointCloud<pcl::PointXYZ>& cloud);
base::PointCloud FromPcl(const pcl::PointCloud<pcl::PointNormal>& cloud);

/// Silence PCL's console output (we report errors ourselves).
void QuietPcl();

}  // namespace graspsim
