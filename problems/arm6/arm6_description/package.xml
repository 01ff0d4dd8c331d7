<?xml version="1.0"?>
<package format="3">
  <name>arm6_description</name>
  <version>0.1.0</version>
  <description>A 6-joint arm with one effort command interface per joint, written for evoframework.</description>
  <maintainer email="evoframework@example.com">evoframework</maintainer>
  <license>MIT</license>
  <export><build_type>ament_cmake</build_type></export>
</package>
