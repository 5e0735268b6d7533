<!DOCTYPE PickedPoints>
<PickedPoints>
 <DocumentData>
  <DateTime time="11:24:24" date="2026-12-13"/>
  <User name="lexfilter"/>
  <DataFileName name="sphere"/>
  <templateName name=""/>
 </DocumentData>
 <point x="0.0" y="0.0" z="0.0" name="inside" active="1"/>
</PickedPoints>
