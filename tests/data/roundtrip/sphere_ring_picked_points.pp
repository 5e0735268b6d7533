<!DOCTYPE PickedPoints>
<PickedPoints>
 <DocumentData>
  <DateTime time="10:12:31" date="2020-11-02"/>
  <User name="meshlab"/>
  <DataFileName name="sphere_ring.ply"/>
  <templateName name=""/>
 </DocumentData>
 <point y="0.002" x="-0.001" active="1" z="0.003" name="1"/>
 <point x="0.5" y="0.5" z="0.5" active="0" name="2"/>
 <point name="out top" active="1" x="0" y="0" z="1.5"/>
</PickedPoints>
