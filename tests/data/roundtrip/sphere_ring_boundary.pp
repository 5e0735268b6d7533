<!DOCTYPE PickedPoints>
<PickedPoints>
 <DocumentData>
  <DateTime time="10:14:02" date="2020-11-02"/>
  <User name="meshlab"/>
  <DataFileName name="sphere_ring.ply"/>
  <templateName name=""/>
 </DocumentData>
 <point x="1.004000" y="0.000000" z="0.002000" active="1" name="1"/>
 <point x="0.709935" y="0.709935" z="0.002000" active="1" name="2"/>
 <point x="0.000000" y="1.004000" z="0.002000" active="1" name="3"/>
 <point x="-0.709935" y="0.709935" z="0.002000" active="1" name="4"/>
 <point x="-1.004000" y="0.000000" z="0.002000" active="1" name="5"/>
 <point x="-0.709935" y="-0.709935" z="0.002000" active="1" name="6"/>
 <point x="-0.000000" y="-1.004000" z="0.002000" active="1" name="7"/>
 <point x="0.709935" y="-0.709935" z="0.002000" active="1" name="8"/>
</PickedPoints>
