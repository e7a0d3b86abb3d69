<Grid>
    <Position X="2" Y="2" Dir="0"/>
    <Position X="2" Y="4.5" Dir="0"/>
    <Position X="2" Y="7" Dir="0"/>
    <Position X="2" Y="9.5" Dir="0"/>
    <Position X="2" Y="12" Dir="0"/>
</Grid>
