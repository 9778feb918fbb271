<?xml version="1.0" encoding="UTF-8"?>
<component type="desktop-application">
  <id>org.stickanimator.StickAnimator</id>
  <metadata_license>CC0-1.0</metadata_license>
  <project_license>MIT</project_license>
  <name>StickAnimator</name>
  <summary>Animate a rigged 3D character by drawing stick figures</summary>
  <description>
    <p>
      Draw a stick figure in five strokes, draw it again a few frames later, and watch a
      skinned 3D avatar move through the poses in real time.
    </p>
    <ul>
      <li>Sketch each pose with the mouse or a tablet; drag any point to fix it</li>
      <li>Keyframes on a timeline, smooth in-betweens shown in grey, onion skin</li>
      <li>Say which way each limb points in depth with one click</li>
      <li>Use your own glTF, GLB, VRM or MD5 character; the limbs are found for you</li>
      <li>Export the animation for other tools</li>
    </ul>
  </description>
  <launchable type="desktop-id">org.stickanimator.StickAnimator.desktop</launchable>
  <icon type="stock">org.stickanimator.StickAnimator</icon>
  <categories>
    <category>Graphics</category>
    <category>3DGraphics</category>
  </categories>
  <keywords>
    <keyword>animation</keyword>
    <keyword>stick figure</keyword>
    <keyword>avatar</keyword>
  </keywords>
  <provides>
    <binary>stickanimator</binary>
    <mediatype>application/x-stickanimator</mediatype>
  </provides>
  <requires>
    <display_length compare="ge">768</display_length>
  </requires>
  <recommends>
    <control>pointing</control>
    <control>keyboard</control>
    <control>tablet</control>
  </recommends>
  <content_rating type="oars-1.1"/>
  <releases>
    <release version="0.1.0" date="2026-12-14">
      <description>
        <p>First release: sketch editor, timeline, curves, OpenGL avatar view.</p>
      </description>
    </release>
  </releases>
</component>
