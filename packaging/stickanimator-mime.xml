<?xml version="1.0" encoding="UTF-8"?>
<mime-info xmlns="http://www.freedesktop.org/standards/shared-mime-info">
  <mime-type type="application/x-stickanimator">
    <comment>StickAnimator project</comment>
    <sub-class-of type="application/json"/>
    <glob pattern="*.stick"/>
    <icon name="org.stickanimator.StickAnimator"/>
  </mime-type>
</mime-info>
