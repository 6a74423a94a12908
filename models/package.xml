<?xml version="1.0"?>
<package format="2">
  <name>pichs_drake</name>
  <version>0.1.0</version>
  <description>Robot, obstacle and vehicle models of pichs-drake (package://pichs_drake/...).</description>
  <maintainer email="pichs@example.org">pichs-drake</maintainer>
  <license>BSD-3-Clause</license>
</package>
