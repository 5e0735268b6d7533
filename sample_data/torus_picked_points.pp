<!DOCTYPE PickedPoints>
<PickedPoints>
 <DocumentData>
  <DateTime time="11:24:24" date="2026-12-13"/>
  <User name="lexfilter"/>
  <DataFileName name="torus"/>
  <templateName name=""/>
 </DocumentData>
 <point x="1.0" y="0.0" z="0.0" name="in1" active="1"/>
 <point x="6.123233995736766e-17" y="1.0" z="0.0" name="in2" active="1"/>
 <point x="-1.0" y="1.2246467991473532e-16" z="0.0" name="in3" active="1"/>
 <point x="-1.8369701987210297e-16" y="-1.0" z="0.0" name="in4" active="1"/>
 <point x="0.0" y="0.0" z="0.0" name="out_hole" active="1"/>
</PickedPoints>
